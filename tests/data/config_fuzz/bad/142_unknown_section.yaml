enviroment:
  horizon: 3
