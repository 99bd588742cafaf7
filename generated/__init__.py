"""The generated robot folders (package data of rrarm; written by `make derive`)."""
