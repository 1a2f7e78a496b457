"""MkDocs hook: Sphinx cross-reference roles in docstrings rendered as plain code.

The docstrings are numpydoc and use Sphinx roles (``:func:`load```,
``:class:`Trajectory```) so that ``help()`` and Sphinx users read them as
references. mkdocstrings renders the role's text literally (``:func:load``
followed by the code), so this hook drops the role and keeps the code.
"""

from __future__ import annotations

import re

_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|data|mod|obj|exc|const):(<code>)")


def on_page_content(html: str, **kwargs) -> str:
    """The page's HTML with every ``:role:<code>`` reduced to ``<code>``."""
    return _ROLE.sub(r"\1", html)
