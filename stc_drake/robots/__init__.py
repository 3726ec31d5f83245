"""The robot: model files and packages, meshes, held joints, payload, actuators, the base read
from the model's shapes, and `RobotModel`, the plant seen through q and q̇_v."""
