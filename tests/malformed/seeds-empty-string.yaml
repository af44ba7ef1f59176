families: [n20-m4]
instances: 0
seeds: ','
