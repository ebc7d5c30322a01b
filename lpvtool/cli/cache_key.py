"""The batch cache's signing secret, read at the CLI edge (the batch layer never reads it).

:class:`lpvtool.batch.cache.SpecCache` signs its entries with an HMAC key that must not
live in the cache folder. The CLI takes it from ``$LPVTOOL_CACHE_KEY`` (a CI secret) or
from a key file it creates once under ``$XDG_CONFIG_HOME/lpvtool/``.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["CACHE_KEY_ENV", "cache_secret"]

#: The environment variable that gives the signing secret (for CI: a secret variable).
CACHE_KEY_ENV = "LPVTOOL_CACHE_KEY"


def cache_secret() -> bytes:
    """The secret that signs cache entries; it never lives in the cache folder.

    ``$LPVTOOL_CACHE_KEY`` when set and non-empty; else the contents of
    ``$XDG_CONFIG_HOME/lpvtool/cache.key`` (``~/.config`` by default), created
    with 32 random bytes and mode 0600 on first use.

    Returns
    -------
    bytes
        The HMAC key.
    """
    from_env = os.environ.get(CACHE_KEY_ENV, "")
    if from_env:
        return from_env.encode("utf-8")
    config = Path(os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config")
    path = config / "lpvtool" / "cache.key"
    try:
        secret = path.read_bytes()
        if len(secret) >= 16:
            return secret
    except (FileNotFoundError, NotADirectoryError):
        pass
    import secrets

    fresh = secrets.token_hex(32).encode("ascii")
    tmp = path.with_name(f".cache.key.{os.getpid()}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "wb") as f:
            f.write(fresh)
        os.replace(tmp, path)
    except OSError as exc:
        raise OSError(
            f"cannot create the cache signing key {path} ({exc.strerror or exc}); "
            f"set {CACHE_KEY_ENV} to a secret instead"
        ) from exc
    return fresh
