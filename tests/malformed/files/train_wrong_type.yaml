train:
  epochs: three
