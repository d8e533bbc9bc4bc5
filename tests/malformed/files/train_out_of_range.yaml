train:
  batch_size: 0
