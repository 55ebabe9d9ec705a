"""The RoboCup Soccer Simulator 2D: its protocol, clients, scenarios, and the KB player."""
