"""Tests of vvbench.certificates and of the checkers that read them."""
