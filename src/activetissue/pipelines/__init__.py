"""File pipelines: analysis of tracks and trajectories, tracking of movies, rendering of movies."""
