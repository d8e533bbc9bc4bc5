train:
  ? [a]
  : 1
