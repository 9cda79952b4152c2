"""Mirror law, wall law and the inverse-dynamics torque controller."""
