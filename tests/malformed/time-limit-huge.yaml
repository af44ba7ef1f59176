families: [n20-m4]
instances: 0
budget: {time_limit: 1e300}
