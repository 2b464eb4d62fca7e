"""Images: microscopy-like movies made from trajectories (:mod:`.render`) and nuclei found
and linked in movies (:mod:`.nuclei`). Arrays in, arrays and tables out: the files are the
pipelines' (:mod:`activetissue.pipelines.render`, :mod:`activetissue.pipelines.track`)."""
