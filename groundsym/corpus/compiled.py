"""The compiled inner loop of corpus counting: every line of a block parsed, classified, summed.

:func:`count_lines` (numba, compiled on first use and cached on disk next to this module)
takes the lines of a block, given by their start and end offsets, and for each line:

1. **parses it as pattern (7) in its exact shape**: a head word, a tab, space-separated
   tokens ``word/POS/label/head`` with a word of at least one byte and POS and label
   without ``/``, space, tab or newline and a head index of digits (a word holding ``/`` is
   left to the exact check); once the marker tokens (``det``, ``predet``, ``poss``,
   ``possessive`` labels) are set aside, exactly three content tokens: POS ``NN`` (or
   ``NNS`` with plurals), label ``prep``, POS ``NN`` (or ``NNS``); a tab, a total count of
   1 to MAX_COUNT_DIGITS digits, then a tab or the end of the line (``\\r`` allowed);
2. for a line so **taken** whose first word is an object word or whose third word is a
   location word (ASCII case-insensitive, the singular or plural table by the POS), adds
   its weight to the sums table under (object, location, preposition), the preposition
   only when there is a location. The weight is the total count, or with years the sum of the year
   entries inside the span, every entry checked (``year,count``, at most MAX_COUNT_DIGITS
   digits of count); a line whose entries are not so is handed back in ``bad``;
3. hands back in ``other`` every line it did not take that is a **candidate**: it holds
   ``/prep/`` and a surface word of interest right before ``/NN/`` (a plural before
   ``/NNS/``), ASCII case-insensitive, where the word may end a longer word; with
   every_line, every line it did not take. These get the exact check in Python.

A taken line of interest whose preposition is not yet in the preposition table is handed
back in ``unknown`` (with its object, location, preposition span and weight) instead of
being added; the caller adds the word to the table.

The sums table is open addressing in three arrays (keys, high halves, low halves): a key
packs the three ids, and weights are kept as a high part and 32 low bits, so sums are
exact. The caller keeps the table under half full and drains it into Python integers
when a call reports that a high half passed 2^61 (about 2^93 in all). Plain arrays, no
typed dictionary: the machine code of every function here is cached on disk, so a new
process loads it instead of compiling.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

__all__ = ["HIGH_LIMIT", "LOW_BITS", "MAX_IDS", "count_lines", "index_words", "pack", "unpack"]

_SLASH, _SPACE, _TAB, _CR = 47, 32, 9, 13
_ZERO, _NINE, _COMMA = 48, 57, 44
#: Weights are split into a high part and this many low bits.
LOW_BITS = 32
_LOW_MASK = (1 << LOW_BITS) - 1
#: A call reports overflow once a high half passes this (far below 2^63).
HIGH_LIMIT = 1 << 61
_ID_BITS = 21  # object, location and preposition ids in one int64 key
_ID_MASK = (1 << _ID_BITS) - 1
#: Ids a key holds: objects, locations and the prepositions of the compiled table.
MAX_IDS = _ID_MASK - 1

# numba compiles each function on its first call and caches the machine code on disk.
_jit = njit(cache=True, nogil=True)


def pack(obj: int, loc: int, prep: int) -> int:
    """Return the key of an (object id, location id, preposition id), -1 for none."""
    return ((obj + 1) << (2 * _ID_BITS)) | ((loc + 1) << _ID_BITS) | (prep + 1)


def unpack(key: int) -> tuple[int, int, int]:
    """Return the (object id, location id, preposition id) of a key, -1 for none."""
    return (
        (key >> (2 * _ID_BITS)) - 1,
        ((key >> _ID_BITS) & _ID_MASK) - 1,
        (key & _ID_MASK) - 1,
    )


@_jit
def _lower(c: int) -> int:
    return c + 32 if 65 <= c <= 90 else c


@_jit
def _equal(buf: Any, p: int, chars: Any, a: int, n: int, fold: bool) -> bool:
    """Return whether buf[p:p+n] equals chars[a:a+n] (buf in ASCII lower case if fold)."""
    for k in range(n):  # noqa: SIM110 (a plain loop is what numba compiles best)
        if (_lower(buf[p + k]) if fold else buf[p + k]) != chars[a + k]:
            return False
    return True


@_jit
def _find(buf: Any, s: int, e: int, chars: Any, offs: Any) -> int:
    """Return the index of the table word equal to buf[s:e] (case-sensitive), or -1."""
    for w in range(offs.size - 1):
        if offs[w + 1] - offs[w] == e - s and _equal(buf, s, chars, offs[w], e - s, False):
            return w
    return -1


@_jit
def _hash(buf: Any, s: int, e: int) -> Any:
    """Return the FNV-1a hash of buf[s:e] in ASCII lower case, as a non-negative int64."""
    h = np.uint64(14695981039346656037)
    for k in range(s, e):
        h = (h ^ np.uint64(_lower(buf[k]))) * np.uint64(1099511628211)
    return np.int64(h >> np.uint64(1))


@_jit
def index_words(chars: Any, offs: Any) -> Any:
    """Return the hash index of a word table (words in lower case): slot -> word, or -1."""
    n = offs.size - 1
    size = 8
    while size < 2 * n:
        size *= 2
    slots = np.full(size, -1, np.int64)
    for w in range(n):
        h = _hash(chars, offs[w], offs[w + 1]) & (size - 1)
        while slots[h] >= 0:
            h = (h + 1) & (size - 1)
        slots[h] = w
    return slots


@_jit
def _lookup(buf: Any, s: int, e: int, chars: Any, offs: Any, slots: Any) -> int:
    """Return the index of the word equal to buf[s:e] in ASCII lower case, or -1."""
    mask = slots.size - 1
    h = _hash(buf, s, e) & mask
    n = e - s
    while True:
        w = slots[h]
        if w < 0:
            return -1
        if offs[w + 1] - offs[w] == n and _equal(buf, s, chars, offs[w], n, True):
            return w
        h = (h + 1) & mask


@_jit
def _ends_with_word(buf: Any, lo: int, p: int, chars: Any, offs: Any) -> bool:
    """Return whether buf[..p] ends with a table word (ASCII-folded), not before lo."""
    for w in range(offs.size - 1):
        n = offs[w + 1] - offs[w]
        if p - n >= lo and _equal(buf, p - n, chars, offs[w], n, True):
            return True
    return False


@_jit
def _holds(buf: Any, s: int, e: int, needle: Any) -> bool:
    """Return whether buf[s:e] holds needle."""
    n = needle.size
    first = needle[0]
    for p in range(s, e - n + 1):  # noqa: SIM110 (numba)
        if buf[p] == first and _equal(buf, p, needle, 0, n, False):
            return True
    return False


@_jit
def _is_candidate(
    buf: Any, s: int, e: int, words: Any, word_offs: Any, plurals: Any, plural_offs: Any,
    prep_label: Any,
) -> bool:  # fmt: skip
    """Return whether buf[s:e] holds /prep/ and a word of interest right before /NN/."""
    if not _holds(buf, s, e, prep_label):
        return False
    for p in range(s, e - 3):
        if buf[p] != _SLASH or buf[p + 1] != 78 or buf[p + 2] != 78:
            continue
        if buf[p + 3] == _SLASH:
            if _ends_with_word(buf, s, p, words, word_offs):
                return True
        elif (
            plural_offs.size > 1 and p + 4 < e and buf[p + 3] == 83 and buf[p + 4] == _SLASH
        ) and _ends_with_word(buf, s, p, plurals, plural_offs):
            return True
    return False


@_jit
def _is_prep_label(buf: Any, s: int, e: int, prep_label: Any) -> bool:
    """Return whether buf[s:e] is the label between the slashes of prep_label (/prep/)."""
    return e - s == prep_label.size - 2 and _equal(buf, s, prep_label, 1, e - s, False)


@_jit
def _field_end(buf: Any, j: int, le: int) -> int:
    """Return the end of the field at j: the first '/', space or tab, or le."""
    while j < le and buf[j] != _SLASH and buf[j] != _SPACE and buf[j] != _TAB:
        j += 1
    return j


@_jit
def _noun(buf: Any, s: int, e: int, plurals: bool) -> int:
    """Return 0 for POS NN, 1 for NNS (only with plurals), -1 for any other."""
    if e - s == 2 and buf[s] == 78 and buf[s + 1] == 78:
        return 0
    if plurals and e - s == 3 and buf[s] == 78 and buf[s + 1] == 78 and buf[s + 2] == 83:
        return 1
    return -1


@_jit
def _number(buf: Any, j: int, e: int, digits: int) -> tuple[int, int]:
    """Return the end of the digits at j and the value of the first ``digits`` of them."""
    start = j
    value = 0
    while j < e and _ZERO <= buf[j] <= _NINE:
        if j - start < digits:
            value = value * 10 + (buf[j] - _ZERO)
        j += 1
    return j, value


@_jit
def _year_weight(buf: Any, s: int, e: int, low: int, high: int, digits: int) -> tuple[int, int]:
    """Return (high, low) halves of the sum of the entries of buf[s:e] inside [low, high].

    buf[s:e] is what follows the total count: ``\\tyear,count`` entries, then any \\r. The
    high half is -1 when an entry is not ``year,count``, a count has more than digits, or
    a year has more digits than an int64 holds while the span reaches 10^17.
    """
    while e > s and buf[e - 1] == _CR:
        e -= 1
    hi = 0
    lo = 0
    j = s
    while j < e:
        if buf[j] != _TAB:
            return -1, 0
        j += 1
        y0 = j
        year = 0
        big = False  # more digits than an int64 holds: past 10^18
        while j < e and _ZERO <= buf[j] <= _NINE:
            if year > 10**17:
                big = True
            else:
                year = year * 10 + (buf[j] - _ZERO)
            j += 1
        if j == y0 or j >= e or buf[j] != _COMMA:
            return -1, 0
        j += 1
        c0 = j
        j, count = _number(buf, j, e, digits)
        if j == c0 or j - c0 > digits:
            return -1, 0
        if big:
            if high >= 10**17:
                return -1, 0  # the caller sums this line with Python's integers
            continue
        if low <= year <= high:
            lo += count & _LOW_MASK
            hi += (count >> LOW_BITS) + (lo >> LOW_BITS)
            lo &= _LOW_MASK
    return hi, lo


@_jit
def _add(keys: Any, highs: Any, lows: Any, used: Any, key: int, hi: int, lo: int) -> bool:
    """Add (hi, lo) to key's sums in the open-addressing table; return whether it overflowed.

    keys holds -1 in free slots; its size is a power of two, and the caller keeps used[0]
    (the slots taken) under half of it.
    """
    mask = keys.size - 1
    h = (key ^ (key >> 17) ^ (key >> 31) ^ (key >> 45)) & mask
    while keys[h] != key:
        if keys[h] < 0:
            keys[h] = key
            used[0] += 1
            break
        h = (h + 1) & mask
    lo += lows[h]
    hi += highs[h] + (lo >> LOW_BITS)
    lows[h] = lo & _LOW_MASK
    highs[h] = hi
    return hi > HIGH_LIMIT


@_jit
def count_lines(
    buf: Any, starts: Any, ends: Any,
    objects: Any, object_offs: Any, object_slots: Any, object_ids: Any,
    plural_objects: Any, plural_object_offs: Any, plural_object_slots: Any,
    plural_object_ids: Any,
    locations: Any, location_offs: Any, location_slots: Any, location_ids: Any,
    plural_locations: Any, plural_location_offs: Any, plural_location_slots: Any,
    plural_location_ids: Any,
    words: Any, word_offs: Any, plurals: Any, plural_offs: Any, markers: Any, marker_offs: Any,
    preps: Any, prep_offs: Any, prep_slots: Any, prep_label: Any,
    admit_plurals: bool, every_line: bool, use_years: bool, low: int, high: int, digits: int,
    keys: Any, highs: Any, lows: Any, used: Any,
    other: Any, bad: Any, unknown: Any, unknown_what: Any,
) -> tuple[int, int, int, int, bool]:  # fmt: skip
    """Count the lines buf[starts[i]:ends[i]]; return (taken, others, bad, unknown, overflow).

    other, bad and unknown receive line indices; unknown_what[k] the (object, location,
    preposition start, preposition end, high, low) of unknown[k].
    """
    taken = 0
    n_other = 0
    n_bad = 0
    n_unknown = 0
    overflow = False
    for i in range(starts.size):
        ls = starts[i]
        le = ends[i]
        took = False
        j = ls
        while j < le and buf[j] != _TAB:
            j += 1
        if j < le:
            j += 1
            k = 0
            good = True
            f0 = f1 = t0 = t1 = ps = pe = 0
            fnoun = tnoun = -1
            while True:
                # word/POS/label/digits, then a space or a tab; the word not empty
                ws = j
                we = _field_end(buf, ws, le)
                if we == ws or we >= le or buf[we] != _SLASH:
                    good = False
                    break
                p0 = we + 1
                p1 = _field_end(buf, p0, le)
                if p1 >= le or buf[p1] != _SLASH:
                    good = False
                    break
                l0 = p1 + 1
                l1 = _field_end(buf, l0, le)
                if l1 >= le or buf[l1] != _SLASH:
                    good = False
                    break
                j = l1 + 1
                while j < le and _ZERO <= buf[j] <= _NINE:
                    j += 1
                if j == l1 + 1 or j >= le or (buf[j] != _SPACE and buf[j] != _TAB):
                    good = False
                    break
                if _find(buf, l0, l1, markers, marker_offs) < 0:
                    if k == 0 or k == 2:
                        noun = _noun(buf, p0, p1, admit_plurals)
                        if noun < 0:
                            good = False
                            break
                        if k == 0:
                            f0, f1, fnoun = ws, we, noun
                        else:
                            t0, t1, tnoun = ws, we, noun
                    elif k == 1:
                        if not _is_prep_label(buf, l0, l1, prep_label):
                            good = False
                            break
                        ps, pe = ws, we
                    else:
                        good = False
                        break
                    k += 1
                sep = buf[j]
                j += 1
                if sep == _TAB:
                    break
            if good and k == 3:
                d0 = j
                j, total = _number(buf, j, le, digits)
                if 1 <= j - d0 <= digits:
                    if j < le and buf[j] == _TAB:
                        took = True
                    else:
                        r = j
                        while r < le and buf[r] == _CR:
                            r += 1
                        took = r == le
        if took:
            taken += 1
            if fnoun == 0:
                w = _lookup(buf, f0, f1, objects, object_offs, object_slots)
                obj = object_ids[w] if w >= 0 else -1
            else:
                w = _lookup(buf, f0, f1, plural_objects, plural_object_offs, plural_object_slots)
                obj = plural_object_ids[w] if w >= 0 else -1
            if tnoun == 0:
                w = _lookup(buf, t0, t1, locations, location_offs, location_slots)
                loc = location_ids[w] if w >= 0 else -1
            else:
                w = _lookup(
                    buf, t0, t1, plural_locations, plural_location_offs, plural_location_slots
                )
                loc = plural_location_ids[w] if w >= 0 else -1
            if obj < 0 and loc < 0:
                continue
            if use_years:
                hi, lo = _year_weight(buf, j, le, low, high, digits)
                if hi < 0:
                    bad[n_bad] = i
                    n_bad += 1
                    continue
            else:
                hi, lo = total >> LOW_BITS, total & _LOW_MASK
            prep = -1
            if loc >= 0:
                prep = _lookup(buf, ps, pe, preps, prep_offs, prep_slots)
                if prep < 0:
                    unknown[n_unknown] = i
                    unknown_what[n_unknown, 0] = obj
                    unknown_what[n_unknown, 1] = loc
                    unknown_what[n_unknown, 2] = ps
                    unknown_what[n_unknown, 3] = pe
                    unknown_what[n_unknown, 4] = hi
                    unknown_what[n_unknown, 5] = lo
                    n_unknown += 1
                    continue
            key = ((obj + 1) << (2 * _ID_BITS)) | ((loc + 1) << _ID_BITS) | (prep + 1)
            if _add(keys, highs, lows, used, key, hi, lo):
                overflow = True
        elif every_line or _is_candidate(
            buf, ls, le, words, word_offs, plurals, plural_offs, prep_label
        ):
            other[n_other] = i
            n_other += 1
    return taken, n_other, n_bad, n_unknown, overflow
