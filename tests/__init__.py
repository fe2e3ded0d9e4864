"""arcpath's tests (a package, so test modules share :mod:`tests.common`)."""
