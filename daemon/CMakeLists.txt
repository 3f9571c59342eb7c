# articulad, the live capture-and-process daemon, arrives with the live daemon
# issue (roadmap step 2); nothing is built here yet.
