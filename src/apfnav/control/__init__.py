"""The controller core (numpy only; compiled kernels optional): the paper's Figure 2."""
