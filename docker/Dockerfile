# quadsitl SITL daemon: a MAVLink 2 quadrotor on UDP (PX4 port layout).
#   docker build -f docker/Dockerfile -t quadsitl .
#   docker run --rm -p 18570:18570/udp -p 14580:14580/udp quadsitl
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1
WORKDIR /opt/quadsitl
COPY pyproject.toml README.md ./
COPY firmware_sim ./firmware_sim
COPY mission ./mission
COPY quadsitl ./quadsitl
COPY qsconfig ./qsconfig
RUN pip install . && useradd --create-home --uid 1000 sitl && mkdir -p /state && chown sitl /state
USER sitl
VOLUME ["/state"]
# instance 0: GCS link 18570, API link 14580 (instance i adds i to both)
EXPOSE 18570/udp 14580/udp
ENTRYPOINT ["quadsitl"]
# 0.0.0.0 reaches beyond the container: commands must be signed. Create the key once with
#   docker run --rm -v quadsitl-state:/state quadsitl key new /state/signing.key
CMD ["up", "--bind", "0.0.0.0", "--state-dir", "/state", "--signing-key", "/state/signing.key"]
