"""Methods the planner is compared against: the seed's decentralized force method (force)."""
