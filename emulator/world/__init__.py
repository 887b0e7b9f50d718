"""The robot's world: its rigid body on the floor, the arena, and the truth sensors see."""
