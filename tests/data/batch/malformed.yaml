# Malformed YAML: an unclosed flow sequence. lpvtool check exits 2 on it.
name: malformed
parameters:
  theta: [1, 3
states: [x]
