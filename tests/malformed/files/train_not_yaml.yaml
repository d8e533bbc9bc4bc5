train: [epochs: 2
