"""The closed loop's decisions: navigators (one per stack), the Fig. 4 supervisor and the collision monitor."""
