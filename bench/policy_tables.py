"""The study pages' headline figures under the one statistics policy
(shearbox.studies.pages.policy_tables: the command line and what it prints)."""

from shearbox.studies.pages.policy_tables import main

if __name__ == "__main__":
    raise SystemExit(main())
