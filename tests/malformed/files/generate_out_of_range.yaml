width: -160
