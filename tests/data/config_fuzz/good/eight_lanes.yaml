scenario: {name: figure_eight, figure_eight: {lanes: 2}}
