train:
  epochs: 2
--set
train.lr=0.01
data.num_views=2
model.head_width=32
