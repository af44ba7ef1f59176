families: [n20-m4]
instances: 0
workers: 100000000000000000000
