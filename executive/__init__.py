"""The central executive: world memory, problems from memory, planning, dispatch, monitoring."""
