"""Builds the C stepping loop `hyperlpv_campaign/_batch.c` as a plain shared library inside
the package (loaded with ctypes; docs/campaign.md §4). Optional: without a C compiler the
install still succeeds and the Python stepping loop runs (same results, slower; the tests
say so). Metadata is in pyproject.toml."""

from setuptools import Extension, setup

setup(ext_modules=[Extension("hyperlpv_campaign._batch", ["hyperlpv_campaign/_batch.c"],
                             extra_compile_args=["-O2"], optional=True)])
