image: input.yaml
resolution: 0.05
