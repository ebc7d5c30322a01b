# Excluded by --exclude '*_wip.yaml' in the tests; it would be a bad spec otherwise.
name: wip
