"""A hostile round: unusual-but-legitimate and hostile inputs on every user surface, as a user gives them.

Each case asserts the right behaviour (a one-line refusal naming the key with status 2, no partial file, a
number within a bound derived independently). A case that fails now is marked ``xfail(strict=True)`` with the
defect in one line, so that its fix turns the mark into an error to remove.
"""
