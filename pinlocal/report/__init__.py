"""Output formatting of results (the top layer beside viz and cli): JSON documents, text, LaTeX, HTML.

The engine modules (expansion, local, analysis, minors) compute results and never import this
package; the command line and user code render them here.

* :mod:`pinlocal.report.expansion` -- Taylor terms of an :class:`~pinlocal.expansion.Expansion`
  (``expansion_json``, ``expansion_text``, ``expansion_latex``; ``poly_terms_json``, ``format_coefficient``).
* :mod:`pinlocal.report.analysis` -- an :class:`~pinlocal.analysis.Analysis`
  (``analysis_json``, ``analysis_text``, ``analysis_html``, ``type_description``).
* :mod:`pinlocal.report.minors` -- a :class:`~pinlocal.minors.MinorsResult`
  (``minors_json``, ``minors_text``, ``minor_sympy``).
"""
from __future__ import annotations

from .analysis import analysis_html, analysis_json, analysis_text, type_description
from .expansion import (expansion_json, expansion_latex, expansion_text, format_coefficient, poly_terms_json,
                        poly_to_sympy)
from .minors import minor_sympy, minors_json, minors_text

__all__ = ["expansion_json", "expansion_text", "expansion_latex", "poly_terms_json", "poly_to_sympy",
           "format_coefficient", "analysis_json", "analysis_text", "analysis_html", "type_description",
           "minors_json", "minors_text", "minor_sympy"]
