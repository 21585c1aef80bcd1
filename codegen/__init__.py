"""contactgen: symbolic code generator for dynamic contact manipulation controllers.

The chain follows Srinivasa, Erdmann and Mason, "Control Synthesis for Dynamic
Contact Manipulation": scene -> contact kinematics (G_c, J_c) -> friction cones
(F) -> contact acceleration cone A and its face normals F_A -> phase terms
(u1, u2, u3) -> s'' bounds -> C.
"""

__version__ = "0.1.0"
