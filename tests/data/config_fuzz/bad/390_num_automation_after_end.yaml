env: {horizon: 10}
eval: {automation_on_s: 100}
