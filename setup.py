"""Build of pfcmc's one compiled module (pfcmc/_blocks.pyx: the node-block loops, pfcmc/blocks.py says why);
everything else is in pyproject.toml."""
from Cython.Build import cythonize
from setuptools import Extension, setup

setup(ext_modules=cythonize([Extension("pfcmc._blocks", ["pfcmc/_blocks.pyx"], extra_compile_args=["-O3"])],
                            compiler_directives={"language_level": 3}))
