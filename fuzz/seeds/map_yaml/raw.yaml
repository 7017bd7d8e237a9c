image: map.pgm
resolution: 0.001
origin: [0, 0, 0]
negate: 1
mode: raw
