width: wide
