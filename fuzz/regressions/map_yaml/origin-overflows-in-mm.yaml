image: map.png
resolution: 0.05
origin: [1e306, 0, 0]
