train:
  epochs: 2
  learning_rate: 0.01
