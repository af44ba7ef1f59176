families: [n20-m4]
instances: 0
budget: {work_limit: 1e30}
