"""MkDocs hook: render the Sphinx roles of the docstrings (``:class:`X```) as code.

The package's docstrings use Sphinx cross-reference roles (``:class:``, ``:func:``,
``:mod:``, ...), which mkdocstrings renders literally as ``:class:<code>X</code>``. This
hook drops the role and a leading ``~`` so the API page shows plain ``X`` in code.
"""

from __future__ import annotations

import re

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|data|attr|obj|exc|const):<code>~?")


def on_page_content(html: str, **kwargs: object) -> str:
    return _ROLE.sub("<code>", html)
