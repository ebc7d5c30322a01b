# Excluded by --exclude 'drafts/*' in the tests; it would be a bad spec otherwise.
name: draft
