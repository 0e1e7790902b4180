"""Learning from the optimiser: network inputs, labelled data sets, the 4:100:100:1 network, DAgger."""
