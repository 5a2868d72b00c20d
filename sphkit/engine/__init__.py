"""A scheme becomes a time loop: assembly of the stages, their order, the formulation's
loop, energy accounting, the simulation.
"""
