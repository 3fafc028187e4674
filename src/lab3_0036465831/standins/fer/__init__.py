"""The stand-in fer-bc-ground-floor.bag: the floor plan, the laser's ray casting, the mission."""
