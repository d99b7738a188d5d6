"""The experiments of ``pyco reproduce``, one module each; :func:`build` makes a module's record.

An experiment module has four functions, each of one kind of work:

* ``run(ctx) -> data``: every simulation (sweeps through ``ctx.sweep``, single runs, the
  analysis' lines); nothing is compared or written as text here.
* ``numbers(data) -> record``: the numbers: ``title``, ``section``, ``comparisons`` (rows of
  :func:`pyco.reproduce.compare.compare`), ``failed`` (every run that did not detect, converge or
  land: :func:`pyco.reproduce.context.failed`), ``fits``, ``settings``, ``notes``, and ``_data``
  for the figure.  Keys starting with ``_`` are not written to ``results.json`` (what the prose
  needs beyond the saved numbers goes there).
* ``prose(record) -> [sentences]``: the findings, each computed from the record's numbers.
* ``figure(out, name, data, title) -> [file names]``: draws ``record["_data"]``
  (:func:`pyco.reproduce.figures.scatter` for a sweep's scatter).

See :mod:`pyco.reproduce` for how to add one.
"""

from __future__ import annotations


def build(module, ctx) -> dict:
    """The record of an experiment module: its runs, their numbers, and the sentences on them."""
    record = module.numbers(module.run(ctx))
    record["findings"] = module.prose(record)
    return record
