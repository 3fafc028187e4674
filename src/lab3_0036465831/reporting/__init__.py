"""What makes media/ and the submission: the answer sheet and the facts it is built from."""
