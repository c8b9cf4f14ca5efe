"""Solver backends, one module each: HiGHS (LP) and ProxSuite (QP)."""
