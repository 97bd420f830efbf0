"""The encoder's pretraining corpus: varied instances of the catalog's categories and of further ones.

See :mod:`~vlgrasp_agents.encoders.corpus.instances` for how instances are drawn and how the unseen split
is kept out, and ``docs/encoder_corpus.md`` for what the corpus holds.
"""

from vlgrasp_agents.encoders.corpus.categories import CATEGORIES, Category
from vlgrasp_agents.encoders.corpus.instances import (
    MATCH_TOLERANCE,
    CorpusObject,
    corpus_catalog,
    sample_instances,
    unseen_matches,
)

__all__ = [
    "CATEGORIES",
    "MATCH_TOLERANCE",
    "Category",
    "CorpusObject",
    "corpus_catalog",
    "sample_instances",
    "unseen_matches",
]
