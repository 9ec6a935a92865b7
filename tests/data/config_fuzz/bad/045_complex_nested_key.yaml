env:
  ? [horizon]
  : 5
