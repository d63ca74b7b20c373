
< tracking model >
