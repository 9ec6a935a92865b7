# Fahrzeug über 30 km/h — été
seed: 7
