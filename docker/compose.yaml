# docker compose -f docker/compose.yaml up --build
# The vehicle binds 0.0.0.0 inside the container; the mapped ports reach it from the host
# (MAVSDK udpout://127.0.0.1:14580, MAVProxy --master=udpout:127.0.0.1:18570), and from boot it
# sends to QGroundControl (udp 14550) and udpin clients (14540) on the host.
services:
  quadsitl:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: quadsitl:latest
    command:
      - up
      - --bind=0.0.0.0
      - --state-dir=/state
      # commands must be signed; create the key first:
      #   docker compose -f docker/compose.yaml run --rm quadsitl key new /state/signing.key
      - --signing-key=/state/signing.key
      - --speed=1
      - --gcs-target=host.docker.internal:14550
      - --api-target=host.docker.internal:14540
    ports:
      - "18570:18570/udp"
      - "14580:14580/udp"
    extra_hosts:
      - "host.docker.internal:host-gateway"
    volumes:
      - quadsitl-state:/state
    stop_signal: SIGTERM
    stop_grace_period: 10s
    restart: unless-stopped

volumes:
  quadsitl-state: {}
