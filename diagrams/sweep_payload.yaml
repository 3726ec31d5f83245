# How the margin falls with the load in the hand and the speed of the move: the
# carry_payload scenario with 0–3 kg and the path done in 4–12 s.
scenario: carry_payload
parameters:
  - {key: payload.mass, linspace: [0.0, 3.0, 7]}
  - {key: path.duration, linspace: [4.0, 12.0, 5]}
