"""ricl.verify: the thesis's claims as data, scenarios, reports and the ``ricl`` command."""
