"""Build of pfcmc's one compiled module (pfcmc/fem/linalg/_node_blocks.pyx: the node-block loops, pfcmc/fem/linalg/node_blocks.py says why);
everything else is in pyproject.toml."""
from Cython.Build import cythonize
from setuptools import Extension, setup

setup(ext_modules=cythonize([Extension("pfcmc.fem.linalg._node_blocks", ["pfcmc/fem/linalg/_node_blocks.pyx"], extra_compile_args=["-O3"])],
                            compiler_directives={"language_level": 3}))
