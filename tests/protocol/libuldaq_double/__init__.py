"""The fake libuldaq (tests/doubles/libuldaq) driven through the real ``uldaq`` package.

Each scenario runs in a child interpreter (see ``harness``): ``uldaq`` binds
libuldaq at import and the fake reads its FAKE_ULDAQ_* settings on first use.
``child`` holds what every child runs, ``conftest`` the fixtures; the tests are
split by theme: the simulated device's normal life (``test_libuldaq_io``),
what goes wrong on purpose (``test_libuldaq_faults``), the paced scans
(``test_libuldaq_scans``) and the plant behind the A/D (``test_libuldaq_plant``).
"""
