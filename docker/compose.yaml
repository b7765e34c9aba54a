# docker compose -f docker/compose.yaml up --build
# Set NULLSPACE_TOKEN in the environment or in an .env file beside this one.
services:
  nullspace:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: nullspace:latest
    ports:
      - "8080:8080"
    environment:
      NULLSPACE_TOKEN: ${NULLSPACE_TOKEN:?set NULLSPACE_TOKEN}
      RUST_LOG: info
    volumes:
      - nullspace-data:/data
    restart: unless-stopped
    stop_signal: SIGTERM
    stop_grace_period: 15s
volumes:
  nullspace-data:
