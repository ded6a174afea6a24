"""The leaderboard: every controller on every track, paired statistics, tables, figures, submissions."""
