- name: a-list-not-a-mapping
  duration: 2.0
