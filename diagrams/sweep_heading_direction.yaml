# Where can the reference robot move its hand safely? The paper's simulation 2
# (its arm swung out to 60°) with the start heading and the path's direction
# varied over the full circle: stc-drake sweep sweep_heading_direction --out DIR
scenario: paper_sim2
parameters:
  - {key: initial_heading_deg, linspace: [0, 330, 12]}
  - {key: path.direction_deg, linspace: [0, 330, 12]}   # the paper's 0.76 m, turned to this world heading
