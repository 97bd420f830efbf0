"""Object catalog: procedural objects with language attributes, and external URDF folders.

>>> from vlgrasp_env.objects import ObjectCatalog
>>> catalog = ObjectCatalog.default()
>>> spec = catalog["banana"]; path = catalog.urdf_path("banana")   # doctest: +SKIP
"""

from vlgrasp_env.objects.catalog import CATALOG_VERSION, ObjectCatalog, cache_root
from vlgrasp_env.objects.spec import SPLITS, ObjectSpec, UnknownObjectError

__all__ = ["CATALOG_VERSION", "SPLITS", "ObjectCatalog", "ObjectSpec", "UnknownObjectError", "cache_root"]
