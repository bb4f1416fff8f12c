"""Common sense from text: stream syntactic n-gram files and count prepositional contexts.

- :mod:`~groundsym.corpus.reader`: gzip (magic bytes, multi-member, ISA-L inflate) or plain
  text, in blocks of whole lines;
- :mod:`~groundsym.corpus.ngrams`: tokens, lines and pattern (7);
- :mod:`~groundsym.corpus.counting`: one file's counts (every line through the compiled
  fast path of :mod:`~groundsym.corpus.compiled`, the candidate lines it does not take
  parsed exactly), merged into a :class:`~groundsym.knowledge.KnowledgeBase`;
- :mod:`~groundsym.corpus.distributed`: one task per file on a Dask cluster.
"""

from groundsym.corpus.counting import (
    MAX_EXAMPLES,
    CountSpec,
    CountSpecError,
    Tally,
    count_file,
    count_file_reference,
    count_files,
    parse_synonyms,
    parse_years,
)

__all__ = [
    "MAX_EXAMPLES",
    "CountSpec",
    "CountSpecError",
    "Tally",
    "count_file",
    "count_file_reference",
    "count_files",
    "parse_synonyms",
    "parse_years",
]
