image: map.png
resolution: 0.01
mode: scale
negate: true
