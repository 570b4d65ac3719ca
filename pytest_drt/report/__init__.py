"""Reports of drt campaigns: plain data (``data``), the terminal table (``summary``), the HTML
page (``html``, with matplotlib plots from ``plots``) and the JSON schema (``schema.json``)."""
