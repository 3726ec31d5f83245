"""The planner on a real robot: its LCM messages, the station's hardware face, the robot's
driver and the wire's safety rules."""
