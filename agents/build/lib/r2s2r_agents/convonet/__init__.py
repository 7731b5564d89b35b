"""ConvONet (Peng et al., ECCV 2020), object-level 3-plane model, as the occupancy model of Real2Sim.

``model`` holds the network, ``occupancy`` adapts a trained network to MISE's batched
callback, ``train`` builds the dataset from train scenes and fits the network.
"""
