"""pytest configuration for the tests of the generated C against tests/reference.py.

Run:  .venv/bin/python -m pytest tests -n 2          (all)
      .venv/bin/python -m pytest tests -m "not slow"  (quick)
"""


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: takes more than about 20 s (deselect with -m 'not slow')")
