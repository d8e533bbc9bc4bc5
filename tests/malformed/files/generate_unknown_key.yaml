width: 160
heigth: 120
