install(FILES linenavd.service DESTINATION lib/systemd/system)
