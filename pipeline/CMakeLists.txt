# Stage algorithms more than one tool runs (a tool never includes another
# tool's code): above formats, below tools.
add_subdirectory(labeling)
add_subdirectory(subject)
