"""Sparse linear algebra of the FE solve, numerics a user never needs to open.

- node_blocks (compiled loops in _node_blocks.pyx): the 2 x 2 node-block storage of a symmetric
  matrix's upper triangle: its pattern, the summation of element pairs into it, the sum of two, the
  product with a vector;
- block_assembly: the FE assembly that sums element matrices straight into those node blocks;
- solvers: the sparse direct solvers (PARDISO, SuperLU) behind one function, and the node-block matrix
  type they factorise;
- sweep: the reduced-basis frequency sweep over one factorisation;
- ordering: the fill-reducing nested-dissection ordering of the mesh;
- memory: handing freed heap memory back to the system between stages.
"""
