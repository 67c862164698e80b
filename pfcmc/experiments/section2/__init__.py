"""The paper's section-2 experiment: 3D spheres vs 2D cuts vs 2D gravimetric disks.

* :mod:`.grading`   sphere diameters following the gradation
* :mod:`.spheres`   3D frictionless gravity deposition (MuJoCo)
* :mod:`.sections`  planar cuts (exact circles) and ball contact networks
* :mod:`.experiment` the whole experiment from a ``kind: section2`` study file
"""
